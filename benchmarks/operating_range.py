"""Throughput of the batch analyses: speeds per second of `speed_sweep`, samples per second of
`tolerance_study`, against a Python loop of single solves, float64 and float32.

The paper's stage, default (solid) ring model, the periodic orbit (the default method),
default solver settings. For each precision (one process each):

- `speed_sweep` over N speeds in 600–3000 rpm (N = 8, 64; `sweep`'s default chunks and workers), against a loop
  of single jitted `load_sharing` calls at the same speeds (the loop is timed up to 8
  speeds and projected past that from the single solve);
- `tolerance_study` of N samples (N = 1, 64, 1024; chunks of min(N, 64)) under a
  tangential pin tolerance of +-20 um (uniform) and a ring-mesh error of +-2 um, against
  the single solve's time per sample;
- the largest difference between a batch's coefficients and the single solves' (first
  8 rows).

Compile time is excluded (a warm-up call first); times are the best of the repeats.

    .venv/bin/python benchmarks/operating_range.py --json benchmarks/operating_range.json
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

SPEEDS = (8, 64)
SAMPLES = (1, 64, 1024)
RPM = np.pi / 30.0


def _time(fn, repeats: int) -> float:
    fn()  # warm-up (compiles)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(dtype: str, repeats: int) -> list[dict]:
    import jaxgear as jg

    s = jg.paper_system()
    single = jax.jit(lambda w: jg.load_sharing(jg.replace(s, input_speed=w)).internal)
    t_single = _time(lambda: jax.block_until_ready(single(s.operating.input_speed)), repeats)
    rows = []
    for n in SPEEDS:
        speeds = np.linspace(600.0, 3000.0, n) * RPM

        def batch(speeds=speeds):
            return jg.speed_sweep(s, speeds, progress=False)

        def loop(speeds=speeds):
            return [float(single(w)) for w in speeds[:8]]

        t_batch = _time(batch, max(1, repeats // 2))
        t_loop = _time(loop, 1) / min(n, 8)
        ref = np.asarray(loop())
        diff = float(np.max(np.abs(batch().column("internal")[:8] - ref)))
        rows.append(
            {
                "dtype": dtype,
                "analysis": "speed_sweep",
                "n": n,
                "single solve (ms)": 1e3 * t_single,
                "loop per point (ms)": 1e3 * t_loop,
                "batch per point (ms)": 1e3 * t_batch / n,
                "points per second": n / t_batch,
                "batch / single": t_batch / n / t_single,
                "max |batch - single|": diff,
            }
        )
        print(json.dumps(rows[-1]), flush=True)
    tolerances = (
        jg.Tolerance.uniform("pin_tangential", 20e-6),
        jg.Tolerance.uniform("ring_mesh_error", 2e-6),
    )
    for n in SAMPLES:

        def study(n=n):
            return jg.tolerance_study(s, tolerances, n, jax.random.key(0), chunk_size=min(n, 64))

        t_batch = _time(study, max(1, repeats // 2) if n < 1024 else 1)
        rows.append(
            {
                "dtype": dtype,
                "analysis": "tolerance_study",
                "n": n,
                "single solve (ms)": 1e3 * t_single,
                "loop per point (ms)": float("nan"),
                "batch per point (ms)": 1e3 * t_batch / n,
                "points per second": n / t_batch,
                "batch / single": t_batch / n / t_single,
                "max |batch - single|": float("nan"),
            }
        )
        print(json.dumps(rows[-1]), flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dtype", choices=["float64", "float32", "both"], default="both")
    args = parser.parse_args()
    rows = []
    if args.dtype == "both":
        # One process per precision (JAX's x64 flag is set once per process).
        for dtype in ("float64", "float32"):
            with tempfile.TemporaryDirectory() as tmp:
                out = pathlib.Path(tmp) / "rows.json"
                cmd = [sys.executable, __file__, "--dtype", dtype, "--json", str(out)]
                subprocess.run([*cmd, "--repeats", str(args.repeats)], check=True)
                rows += json.loads(out.read_text())["rows"]
    else:
        jax.config.update("jax_enable_x64", args.dtype == "float64")
        rows = run(args.dtype, args.repeats)
    result = {"machine": platform.platform(), "cpus": os.cpu_count(), "rows": rows}
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    cols = [
        "single solve (ms)",
        "loop per point (ms)",
        "batch per point (ms)",
        "points per second",
        "batch / single",
    ]
    print("\n| dtype | analysis | n | " + " | ".join(cols) + " | max abs diff |")
    print("|---" * (len(cols) + 4) + "|")
    for r in rows:
        print(
            f"| {r['dtype']} | {r['analysis']} | {r['n']} | "
            + " | ".join(f"{r[c]:.3g}" for c in cols)
            + f" | {r['max |batch - single|']:.1e} |"
        )


if __name__ == "__main__":
    main()
