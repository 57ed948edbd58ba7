"""Per-design cost of a batch sweep against a loop of single solves, float64 and float32.

The paper's stage, sleeve thickness swept over 3–18 mm, the periodic orbit
(the default method). For each precision: one single solve (compiled once,
then timed: min of repeats), a Python loop of single solves over N designs,
and `jaxgear.sweep` with a chunk of N designs (one jitted call), its designs
side by side (`batch="vmap"`) or one after another in the program
(`batch="map"`, the CPU default), for N in 1, 8, 64, 256, one call at a
time (`workers=1`); past 8 designs also in chunks of 8, mapped, one call at
a time and `jaxgear.host_cores()` calls at once (each chunk from its own
thread), and with `sweep`'s defaults (on one CPU device: mapped, the chunk
size of `default_chunk`, the host's cores as workers). Each precision
runs in its own process with one CPU device, and float64 once more with one
host device per core (`XLA_FLAGS=--xla_force_host_platform_device_count`,
the chunk split over them by `jax.shard_map`). Compile time is excluded (a
warm-up call first); the coefficients of the sweep and of the single
solves are compared. The single solve is timed again just after each sweep,
and the ratio is taken against the faster of its two timings.

    .venv/bin/python benchmarks/sweep_throughput.py --json benchmarks/sweep_throughput.json
"""

import argparse
import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

import jax
import numpy as np

SIZES = (1, 8, 64, 256)
BATCHES = ("map", "vmap")
SMALL_CHUNK = 8  # the smallest of `jaxgear.sweep`'s default chunk sizes


def _time(fn, repeats: int) -> float:
    fn()  # warm-up (compiles)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


#: Swept ranges: the sleeve thickness (every design its own ring solve) and a parameter the
#: ring does not depend on (the ring solve is the same for every design of the chunk).
RANGES = {"sleeve_thickness": (3e-3, 18e-3), "pin_tangential": (0.0, 40e-6)}


def run(dtype: str, sizes, repeats: int, param: str = "sleeve_thickness") -> list[dict]:
    import jaxgear as jg

    s = jg.paper_system()
    rows = []
    devices = jax.local_device_count()
    single = jax.jit(lambda t: jg.load_sharing(jg.replace(s, **{param: t})).internal)
    t_single = _time(lambda: jax.block_until_ready(single(float(jg.get_parameter(s, param)))), repeats)
    for n in sizes:
        ts = np.linspace(*RANGES[param], n)

        def loop(ts=ts):
            return [float(single(t)) for t in ts]

        # The loop is timed up to 64 designs; past that it is projected from the single solve.
        t_loop = _time(loop, 1) if n <= 64 else t_single * n
        k = min(n, 16)  # the sweep against single solves, on its first designs
        ref = np.asarray([float(single(t)) for t in ts[:k]])
        # Each size as one chunk, one call at a time (the batch alone); past 8 designs also the
        # default chunks of 8 mapped, one call at a time and `workers` at once (the default).
        configs = [(batch, n, 1) for batch in BATCHES]
        if n > SMALL_CHUNK:
            configs += [("map", SMALL_CHUNK, 1), ("map", SMALL_CHUNK, jg.host_cores())]
            configs += [("auto", None, None)]  # `sweep`'s defaults: its chunk size and workers
        for batch, chunk, workers in configs:

            def sweep(ts=ts, chunk=chunk, batch=batch, workers=workers):
                return jg.sweep(
                    s,
                    {param: ts},
                    outputs=("internal",),
                    chunk_size=chunk,
                    batch=batch,
                    workers=workers,
                    progress=False,
                )

            t_batch = _time(sweep, max(1, repeats // 2))
            # The single solve again, just after: the machine's speed drifts over a run, and
            # the ratio is taken against the faster of the two timings (the stricter one).
            t_after = _time(lambda: jax.block_until_ready(single(float(jg.get_parameter(s, param)))), repeats)
            t_ref = min(t_single, t_after)
            table = sweep()
            diff = float(np.max(np.abs(table.coefficients[:k, 0] - ref)))
            rows.append(
                {
                    "dtype": dtype,
                    "parameter": param,
                    "devices": devices,
                    "batch": table.batch if batch == "auto" else batch,
                    "chunk": table.chunk_size,
                    "workers": table.workers,
                    "defaults": batch == "auto",
                    "designs": n,
                    "single solve (ms)": 1e3 * t_single,
                    "single solve after (ms)": 1e3 * t_after,
                    "loop per design (ms)": 1e3 * t_loop / n,
                    "sweep per design (ms)": 1e3 * t_batch / n,
                    "sweep / single": t_batch / n / t_ref,
                    "max |sweep - loop|": diff,
                }
            )
            print(json.dumps(rows[-1]), flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None)
    parser.add_argument("--sizes", type=int, nargs="*", default=list(SIZES))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dtype", choices=["float64", "float32", "all"], default="all")
    parser.add_argument("--param", choices=list(RANGES), default="sleeve_thickness")
    parser.add_argument("--merge", action="store_true", help="add the rows to those already in --json")
    args = parser.parse_args()
    rows = []
    if args.dtype == "all":
        # One process per precision and device count: JAX's x64 flag is not meant to change
        # inside a process, and the host device count is read when JAX starts.
        cores = os.cpu_count() or 1
        runs = [("float64", 1), ("float32", 1)] + ([("float64", cores)] if cores > 1 else [])
        for dtype, devices in runs:
            with tempfile.TemporaryDirectory() as tmp:
                out = pathlib.Path(tmp) / "rows.json"
                cmd = [sys.executable, __file__, "--dtype", dtype, "--json", str(out)]
                cmd += [
                    "--repeats",
                    str(args.repeats),
                    "--param",
                    args.param,
                    "--sizes",
                    *map(str, args.sizes),
                ]
                flags = os.environ.get("XLA_FLAGS", "")
                env = dict(os.environ, XLA_FLAGS=f"{flags} --xla_force_host_platform_device_count={devices}")
                subprocess.run(cmd, check=True, env=env)
                rows += json.loads(out.read_text())["rows"]
    else:
        jax.config.update("jax_enable_x64", args.dtype == "float64")
        rows = run(args.dtype, args.sizes, args.repeats, args.param)
    if args.merge and args.json and pathlib.Path(args.json).exists():
        rows = json.loads(pathlib.Path(args.json).read_text())["rows"] + rows
    result = {"machine": platform.platform(), "cpus": os.cpu_count(), "ring model": "solid", "rows": rows}
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    cols = [
        "single solve (ms)",
        "single solve after (ms)",
        "loop per design (ms)",
        "sweep per design (ms)",
        "sweep / single",
    ]
    head = "| dtype | parameter | devices | batch | chunk | workers | designs | "
    print("\n" + head + " | ".join(cols) + " | max abs diff |")
    print("|---" * (len(cols) + 8) + "|")
    for r in rows:
        r.setdefault("parameter", "sleeve_thickness")
        print(
            f"| {r['dtype']} | {r['parameter']} | {r['devices']} | {r['batch']}{' (defaults)' if r.get('defaults') else ''} | "
            f"{r.get('chunk', r['designs'])} | "
            f"{r.get('workers', 1)} | {r['designs']} | "
            + " | ".join(f"{r[c]:.3g}" if r.get(c) is not None else "—" for c in cols)
            + f" | {r['max |sweep - loop|']:.1e} |"
        )


if __name__ == "__main__":
    main()
