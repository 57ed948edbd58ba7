"""Where a warm call's time goes, end to end, as a user meets it.

Run: `.venv/bin/python benchmarks/warm_path.py [--json benchmarks/warm_path.json] [--rounds 7]`

On the paper's stage (`paper_system()`, float64, CPU), after a warm-up that
compiles every program, each row is the median (and minimum) over `rounds`
interleaved rounds, timed with `block_until_ready` where an array comes back:

- building a system (`paper_system(sleeve_thickness=t)`) and `replace(system, sleeve_thickness=t)`;
- the ring's structural stiffness at the 25 Chebyshev points of one bolt span
  (`ring_structural_stiffness`), for a new sleeve thickness each call and for the same
  design again;
- `load_sharing(replace(system, sleeve_thickness=t))`, a new t each call, and the same
  design repeated;
- the same with the equal-accuracy transient (`Transient(periods=216)`: the transient
  whose coefficients are within 1e-9 of the periodic orbit's, see
  `periodic_vs_transient.py`), in the same rounds: the baseline of the periodic orbit's
  lead as a user meets it;
- the forward-mode and reverse-mode derivative of the internal coefficient with respect
  to the sleeve thickness (`sensitivity(..., mode=...)`), against the solve.

Both ring models (`SolidRingModel`, the default, and `PaperRingModel`). scipy's
DOP853 and a hand-written loop on the same vector field are timed, solve only, in
`periodic_vs_transient.py`; this script times what lies around the solve.
"""

import argparse
import json
import platform
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import jaxgear as jg  # noqa: E402
from jaxgear._core.chebyshev import chebyshev_points  # noqa: E402
from jaxgear._system.stiffness import RING_DEGREE  # noqa: E402

TRANSIENT_PERIODS = 216  # the equal-accuracy transient of periodic_vs_transient.json


def _ready(x):
    leaves = [leaf for leaf in jax.tree_util.tree_leaves(x) if isinstance(leaf, jax.Array)]
    jax.block_until_ready(leaves)
    return x


def rows_for(ring_model: str, rounds: int) -> dict:
    base = jg.paper_system(ring_model=ring_model)
    span = 2 * np.pi / base.ring_structure.n_bolts
    angles = chebyshev_points(0.0, span, RING_DEGREE)  # where the dynamics samples the ring
    transient = jg.Transient(periods=TRANSIENT_PERIODS)
    fresh = iter(np.linspace(6e-3, 12e-3, 10_000))  # a new thickness for every call

    def new_t():
        return float(next(fresh))

    cases = {
        "paper_system(sleeve_thickness=t)": lambda: jg.paper_system(
            ring_model=ring_model, sleeve_thickness=new_t()
        ),
        "replace(system, sleeve_thickness=t)": lambda: jg.replace(base, sleeve_thickness=new_t()),
        "ring_structural_stiffness, new design": lambda: jg.ring_structural_stiffness(
            jg.replace(base, sleeve_thickness=new_t()), angles
        ),
        "ring_structural_stiffness, same design": lambda: jg.ring_structural_stiffness(base, angles),
        "load_sharing, new design": lambda: jg.load_sharing(jg.replace(base, sleeve_thickness=new_t())),
        "load_sharing, same design": lambda: jg.load_sharing(base),
        "load_sharing transient, new design": lambda: jg.load_sharing(
            jg.replace(base, sleeve_thickness=new_t()), method=transient
        ),
        "sensitivity forward, new design": lambda: jg.sensitivity(
            jg.replace(base, sleeve_thickness=new_t()), outputs="internal", mode="forward"
        ),
        "sensitivity reverse, new design": lambda: jg.sensitivity(
            jg.replace(base, sleeve_thickness=new_t()), outputs="internal", mode="reverse"
        ),
    }
    for fn in cases.values():  # compile everything first
        _ready(fn())
        _ready(fn())
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(rounds):
        for name, fn in cases.items():
            t0 = time.perf_counter()
            _ready(fn())
            times[name].append(time.perf_counter() - t0)
    out = {
        name: {"median_ms": 1e3 * float(np.median(v)), "min_ms": 1e3 * float(np.min(v))}
        for name, v in times.items()
    }
    solve = out["load_sharing, new design"]["median_ms"]
    out["periodic lead over the transient"] = out["load_sharing transient, new design"]["median_ms"] / solve
    out["ring share of a new design's load_sharing"] = (
        out["ring_structural_stiffness, new design"]["median_ms"] / solve
    )
    out["forward derivative / solve"] = out["sensitivity forward, new design"]["median_ms"] / solve
    out["reverse derivative / solve"] = out["sensitivity reverse, new design"]["median_ms"] / solve
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="write the results here")
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    result = {
        "machine": f"{platform.machine()}, {jax.device_count()} {jax.default_backend()} device(s)",
        "rounds": args.rounds,
        "float": "float64",
        "models": {},
    }
    for model in ("solid", "paper"):
        rows = rows_for(model, args.rounds)
        result["models"][model] = rows
        print(f"\n{model} ring model")
        for name, value in rows.items():
            if isinstance(value, dict):
                print(f"  {name:<42} median {value['median_ms']:9.2f} ms   min {value['min_ms']:9.2f} ms")
            else:
                print(f"  {name:<42} {value:9.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
