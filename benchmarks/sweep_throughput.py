"""Per-design cost of a batch sweep against a loop of single solves, float64 and float32.

The paper's stage, sleeve thickness swept over 3–18 mm, the periodic orbit
(the default method). For each precision: one single solve (compiled once,
then timed: min of repeats), a Python loop of single solves over N designs,
and `jaxgear.sweep` with a chunk of N designs (one vmapped, jitted call), for
N in 1, 8, 64, 256. Compile time is excluded (a warm-up call first); the
coefficients of the sweep and of the loop are compared.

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


def _time(fn, repeats: int) -> float:
    fn()  # warm-up (compiles)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(dtype: str, sizes, repeats: int) -> list[dict]:
    import jaxgear as jg

    s = jg.paper_system()
    rows = []
    single = jax.jit(lambda t: jg.load_sharing(jg.replace(s, sleeve_thickness=t)).internal)
    t_single = _time(lambda: jax.block_until_ready(single(6e-3)), repeats)
    for n in sizes:
        ts = np.linspace(3e-3, 18e-3, n)

        def loop(ts=ts):
            return [float(single(t)) for t in ts]

        def batch(ts=ts, n=n):
            return jg.sweep(s, sleeve_thickness=ts, outputs=("internal",), chunk_size=n, progress=False)

        # The loop is timed up to 64 designs; past that it is projected from the single solve.
        t_loop = _time(loop, 1) if n <= 64 else t_single * n
        t_batch = _time(batch, max(1, repeats // 2))
        k = min(n, 16)  # the sweep against single solves, on its first designs
        ref = np.asarray([float(single(t)) for t in ts[:k]])
        diff = float(np.max(np.abs(batch().coefficients[:k, 0] - ref)))
        rows.append(
            {
                "dtype": dtype,
                "designs": n,
                "single solve (ms)": 1e3 * t_single,
                "loop per design (ms)": 1e3 * t_loop / n,
                "sweep per design (ms)": 1e3 * t_batch / n,
                "sweep / single": t_batch / n / t_single,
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
    parser.add_argument("--dtype", choices=["float64", "float32", "both"], default="both")
    args = parser.parse_args()
    rows = []
    if args.dtype == "both":
        # One process per precision: JAX's x64 flag is not meant to change inside a process
        # (constants traced under one setting meet indices of the other).
        for dtype in ("float64", "float32"):
            with tempfile.TemporaryDirectory() as tmp:
                out = pathlib.Path(tmp) / "rows.json"
                cmd = [
                    sys.executable,
                    __file__,
                    "--dtype",
                    dtype,
                    "--json",
                    str(out),
                    "--repeats",
                    str(args.repeats),
                ]
                subprocess.run([*cmd, "--sizes", *map(str, args.sizes)], check=True)
                rows += json.loads(out.read_text())["rows"]
    else:
        jax.config.update("jax_enable_x64", args.dtype == "float64")
        rows = run(args.dtype, args.sizes, args.repeats)
    result = {"machine": platform.platform(), "cpus": os.cpu_count(), "rows": rows}
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    cols = ["single solve (ms)", "loop per design (ms)", "sweep per design (ms)", "sweep / single"]
    print("\n| dtype | designs | " + " | ".join(cols) + " | max abs diff |")
    print("|---" * (len(cols) + 3) + "|")
    for r in rows:
        print(
            f"| {r['dtype']} | {r['designs']} | "
            + " | ".join(f"{r[c]:.3g}" for c in cols)
            + f" | {r['max |sweep - loop|']:.1e} |"
        )


if __name__ == "__main__":
    main()
