"""Cold start of every public entry point: first call in a fresh process, with and without the cache.

For each entry point, three numbers (float64, the paper's stage, CPU):

- cold: a fresh subprocess with JAX's persistent compilation cache off, the
  first call (tracing + compilation + run), after `import jaxgear`; with
  `--cold-repeats N`, the fastest of N such processes (all N are in the JSON);
- warm cache: a fresh subprocess whose persistent cache was filled by the
  cold run before it (so compilation is a disk read);
- warm in-process: the same call again in the cold run's process (min of 3).

Every subprocess runs with `EQX_ON_ERROR=nan`, as the CLI does (equinox's
runtime checks are then storable in the cache; see
`jaxgear.enable_compilation_cache`).

The CLI main job (`jaxgear`) is timed as a whole process, as a user runs it
(no `EQX_ON_ERROR` in its environment): cold with `--no-cache`, warm cache
with a filled cache folder (`--only cli` runs this row alone).

jaxgear compiles its programs with its own XLA options (`jaxgear/_core/program.py`);
each entry point is also run cold with XLA's defaults (`JAXGEAR_XLA_DEFAULTS=1`), in
the same run, for the cold and warm times both ways.

    .venv/bin/python benchmarks/cold_start.py --json benchmarks/cold_start.json

Writes the JSON and prints a Markdown table (pasted into benchmarks/README.md).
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

SETUP = """
import time, json, sys
import jax
jax.config.update("jax_enable_x64", True)
import numpy as np
import jaxgear as jg
s = jg.paper_system()
"""

# name: (code of one call, returning something to block on)
ENTRY_POINTS = {
    "mesh_stiffness": "jg.mesh_stiffness(s, 'ring', n=400, bolt_angle=0.1).mean",
    "ring_structural_stiffness": "jg.ring_structural_stiffness(s, np.linspace(0.0, 0.26, 32))",
    "modes": "jg.modes(s).frequencies",
    "load_sharing transient": "jg.load_sharing(s, method='transient').internal",
    "load_sharing periodic": "jg.load_sharing(s).internal",
    "grad load_sharing internal": (
        "jax.grad(lambda t: jg.load_sharing(jg.replace(s, sleeve_thickness=t)).internal)(6e-3)"
    ),
    "sensitivity 1 parameter": "jg.sensitivity(s, ['sleeve_thickness']).derivative",
    "sensitivity 5 parameters": (
        "jg.sensitivity(s, ['sleeve_thickness', 'pin_tangential', 'mesh_damping_ratio', "
        "'input_speed', 'input_torque']).derivative"
    ),
    "sweep 16 designs": "jg.sweep(s, {'sleeve_thickness': np.linspace(3e-3, 18e-3, 16)}).coefficients",
    "optimise": "jg.optimise(s, max_evaluations=5).values",
}

BODY = """
t0 = time.perf_counter()
out = {call}
jax.block_until_ready(out)
first = time.perf_counter() - t0
again = []
for _ in range({repeats}):
    t0 = time.perf_counter()
    jax.block_until_ready({call})
    again.append(time.perf_counter() - t0)
print("RESULT", json.dumps({{"first": first, "warm": min(again) if again else None}}))
"""


def _env(cache: str | None, xla_defaults: bool = False) -> dict:
    env = dict(os.environ)
    env.pop("JAXGEAR_XLA_DEFAULTS", None)
    if xla_defaults:
        env["JAXGEAR_XLA_DEFAULTS"] = "1"
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    # As the CLI does: equinox's runtime checks as NaN, not host callbacks, so that JAX
    # stores the solves in its persistent cache (see `jaxgear.enable_compilation_cache`).
    env["EQX_ON_ERROR"] = "nan"
    if cache is not None:
        env["JAX_COMPILATION_CACHE_DIR"] = cache
        env["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = "0"
        env["JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES"] = "0"
    return env


def _call(name: str, call: str, cache: str | None, repeats: int, xla_defaults: bool = False) -> dict:
    code = SETUP + BODY.format(call=call, repeats=repeats)
    t0 = time.perf_counter()
    env = _env(cache, xla_defaults)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    lines = [line for line in out.stdout.splitlines() if line.startswith("RESULT ")]
    if out.returncode != 0 or not lines:
        raise RuntimeError(f"{name} failed:\n{out.stderr[-3000:]}")
    return dict(json.loads(lines[-1][7:]), process=wall)


def _cli(cache: str | None, xla_defaults: bool = False) -> float:
    exe = pathlib.Path(sys.executable).with_name("jaxgear")
    args = [str(exe), "--out", tempfile.mkdtemp()]
    env = _env(None, xla_defaults)
    # As a user runs it: the command line sets equinox's error mode itself.
    env.pop("EQX_ON_ERROR", None)
    if cache is None:
        args.append("--no-cache")
    else:
        env["XDG_CACHE_HOME"] = cache  # platformdirs' user cache dir on Linux
    t0 = time.perf_counter()
    out = subprocess.run(args, capture_output=True, text=True, env=env)
    if out.returncode != 0:
        raise RuntimeError(f"CLI failed:\n{out.stderr[-3000:]}")
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None, help="write the results here")
    parser.add_argument("--only", nargs="*", default=None, help="entry point names to run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--cold-repeats",
        type=int,
        default=1,
        help="fresh processes for the cold first call (the fastest is kept)",
    )
    parser.add_argument(
        "--merge", action="store_true", help="replace only the rows run in an existing --json"
    )
    args = parser.parse_args()
    rows = []
    for name, call in ENTRY_POINTS.items():
        if args.only and name not in args.only:
            continue
        with tempfile.TemporaryDirectory() as cache:
            # The fastest of `--cold-repeats` fresh processes (this machine's speed drifts by
            # up to 2x within minutes); every one is kept in the row.
            colds = [_call(name, call, None, args.repeats) for _ in range(args.cold_repeats)]
            cold = min(colds, key=lambda c: c["first"])
            _call(name, call, cache, 0)  # fill the cache
            warm_cache = _call(name, call, cache, 0)
        defaults = _call(name, call, None, args.repeats, xla_defaults=True)
        row = {
            "entry point": name,
            "cold first call (s)": cold["first"],
            "cold process (s)": cold["process"],
            "cold first calls (s)": [c["first"] for c in colds],
            "warm-cache first call (s)": warm_cache["first"],
            "warm-cache process (s)": warm_cache["process"],
            "warm in-process (s)": cold["warm"],
            "XLA defaults: cold first call (s)": defaults["first"],
            "XLA defaults: warm in-process (s)": defaults["warm"],
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    if not args.only or "cli" in args.only:
        with tempfile.TemporaryDirectory() as cache:
            cold = _cli(None)
            _cli(cache)
            warm = _cli(cache)
        rows.append(
            {
                "entry point": "CLI main job (jaxgear)",
                "cold process (s)": cold,
                "warm-cache process (s)": warm,
                "XLA defaults: cold process (s)": _cli(None, xla_defaults=True),
            }
        )
        print(json.dumps(rows[-1]), flush=True)
    if args.merge and args.json and pathlib.Path(args.json).exists():
        new = rows
        old = json.loads(pathlib.Path(args.json).read_text())["rows"]
        names = {o["entry point"] for o in old}
        rows = [next((r for r in new if r["entry point"] == o["entry point"]), o) for o in old]
        rows += [r for r in new if r["entry point"] not in names]
    result = {"machine": platform.platform(), "cpus": os.cpu_count(), "float": "float64", "rows": rows}
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    cols = [
        "cold first call (s)",
        "cold process (s)",
        "warm-cache first call (s)",
        "warm-cache process (s)",
        "warm in-process (s)",
        "XLA defaults: cold first call (s)",
        "XLA defaults: cold process (s)",
        "XLA defaults: warm in-process (s)",
    ]
    print("\n| entry point | " + " | ".join(cols) + " |")
    print("|---" * (len(cols) + 1) + "|")
    for r in rows:
        cells = [f"{r[c]:.3g}" if r.get(c) is not None else "—" for c in cols]
        print(f"| {r['entry point']} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
