"""Designs per second on a GPU, float32 and float64, and how far float32's coefficients lie from float64's.

Run: `.venv/bin/python benchmarks/gpu.py [--json benchmarks/gpu.json] [--sizes 64 256 1024]`

It needs a GPU (a CUDA jaxlib: `pip install -U "jax[cuda12]"`); without one it says so
and exits with status 0, measuring nothing. `--allow-cpu` runs the same measurement on
the CPU (small sizes: a check that the script works, not a GPU number).

What is measured, on the paper's stage (`paper_system()`, the default solid ring, the
periodic orbit): `jaxgear.sweep` over the sleeve thickness (3-18 mm, N designs) with
the designs side by side (`batch="vmap"`, one chunk of N, one call), for each N and
each precision, each precision in a process of its own (JAX's precision is global).
Compile time is reported apart (the first call); the warm call is the median of
`--repeats`. Designs per second is N over the warm call. The float32 coefficients are
compared with float64's, design by design: the largest absolute difference of the
internal and external coefficients (the orbit is computed in nondimensional form, so
float32 is expected to agree to about 1e-5).
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

OUTPUTS = ("external", "internal")


def child(precision: int, sizes: list[int], repeats: int, allow_cpu: bool) -> dict:
    import jax  # noqa: PLC0415 - the precision is set before JAX computes anything

    jax.config.update("jax_enable_x64", precision == 64)
    import jaxgear as jg  # noqa: PLC0415

    backend = jax.default_backend()
    if backend != "gpu" and not allow_cpu:
        return {"backend": backend}
    system = jg.paper_system()
    rows = {}
    for n in sizes:
        ts = np.linspace(3e-3, 18e-3, n)
        t0 = time.perf_counter()
        table = jg.sweep(
            system, {"sleeve_thickness": ts}, outputs=OUTPUTS, batch="vmap", chunk_size=n, workers=1
        )
        first = time.perf_counter() - t0
        warm = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            table = jg.sweep(
                system, {"sleeve_thickness": ts}, outputs=OUTPUTS, batch="vmap", chunk_size=n, workers=1
            )
            warm.append(time.perf_counter() - t0)
        rows[str(n)] = {
            "first_call_s": first,
            "warm_s": float(np.median(warm)),
            "designs_per_s": n / float(np.median(warm)),
            "ok": int(np.sum(table.ok)),
            "coefficients": np.asarray(table.coefficients, dtype=np.float64).tolist(),
        }
    return {"backend": backend, "device": str(jax.devices()[0]), "rows": rows}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="write the results here")
    parser.add_argument("--sizes", type=int, nargs="+", default=[64, 256, 1024])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--allow-cpu", action="store_true", help="measure on the CPU too (a check of the script)"
    )
    parser.add_argument("--child", type=int, choices=(32, 64), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(args.child, args.sizes, args.repeats, args.allow_cpu)))
        return 0
    results = {}
    for precision in (64, 32):
        cmd = [sys.executable, __file__, "--child", str(precision), "--repeats", str(args.repeats), "--sizes"]
        cmd += [str(n) for n in args.sizes] + (["--allow-cpu"] if args.allow_cpu else [])
        out = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ), check=True)
        results[precision] = json.loads(out.stdout.strip().splitlines()[-1])
        if "rows" not in results[precision]:
            print(
                f"benchmarks/gpu.py needs a GPU: JAX's backend here is {results[precision]['backend']!r} "
                "(install a CUDA jaxlib on a machine with an NVIDIA GPU, or pass --allow-cpu); nothing measured."
            )
            return 0
    r64, r32 = results[64], results[32]
    print(
        f"device: {r64['device']} (backend {r64['backend']}); sweep over the sleeve thickness, batch='vmap'"
    )
    print(
        f"{'N':>6} {'f64 designs/s':>14} {'f32 designs/s':>14} {'f64 first (s)':>14} {'f32 first (s)':>14} {'max |f32 - f64|':>16}"
    )
    summary = {"device": r64["device"], "backend": r64["backend"], "rows": {}}
    for n in args.sizes:
        a, b = r64["rows"][str(n)], r32["rows"][str(n)]
        diff = float(np.nanmax(np.abs(np.asarray(a["coefficients"]) - np.asarray(b["coefficients"]))))
        print(
            f"{n:>6} {a['designs_per_s']:>14.1f} {b['designs_per_s']:>14.1f} {a['first_call_s']:>14.1f} "
            f"{b['first_call_s']:>14.1f} {diff:>16.2e}"
        )
        summary["rows"][str(n)] = {
            "float64_designs_per_s": a["designs_per_s"],
            "float32_designs_per_s": b["designs_per_s"],
            "float64_first_call_s": a["first_call_s"],
            "float32_first_call_s": b["first_call_s"],
            "float32_max_abs_difference": diff,
            "ok_float64": a["ok"],
            "ok_float32": b["ok"],
        }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
