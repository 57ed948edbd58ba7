"""Which mesh's coefficient is larger, and which moves more with the sleeve, under each kind of error.

Each planet's mean sun- and ring-mesh loads are equal (its torque balance), so
the mean-based coefficients of the two meshes coincide; the max-based ones
differ only by each mesh's dynamic fluctuation, which the error model sets.
This script runs the paper stage (default solid ring model, periodic orbit,
float64) at t = 6 and 9 mm under one error at a time, on planet 1 only (no
other error), and prints the max- and mean-based coefficients of both meshes
and their change from 6 to 9 mm.

    .venv/bin/python benchmarks/error_trends.py --json benchmarks/error_trends.json
"""

import argparse
import json
import pathlib

import jax
import numpy as np

P = 3


def scenarios():
    one = np.array([1.0, 0.0, 0.0])
    table = np.zeros((P, 1))
    return {
        "pin tangential 50 um": dict(pin_tangential=50e-6 * one),
        "ring-mesh error 5 um": dict(ring_mesh_error=table + 5e-6 * one[:, None]),
        "sun-mesh error 5 um": dict(sun_mesh_error=table + 5e-6 * one[:, None]),
        "tooth thickness +20 um": dict(tooth_thickness_error=20e-6 * one),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    jax.config.update("jax_enable_x64", True)
    import jaxgear as jg

    base = dict(
        sun_mesh_error=np.zeros((P, 1)),
        ring_mesh_error=np.zeros((P, 1)),
        sun_mesh_error_phase=np.zeros((P, 1)),
        ring_mesh_error_phase=np.zeros((P, 1)),
        pin_radial=np.zeros(P),
        pin_tangential=np.zeros(P),
        tooth_thickness_error=np.zeros(P),
    )
    names = ("external", "internal", "mean_based_external", "mean_based_internal")
    rows = []
    for label, kw in scenarios().items():
        err = jg.ErrorModel(**{**base, **kw})
        row = {"error (planet 1 only)": label}
        for t in (6e-3, 9e-3):
            r = jg.load_sharing(jg.paper_system(sleeve_thickness=t, errors=err))
            assert r.status == jg.STATUS.successful, r.message
            for n in names:
                row[f"{n} t={t * 1e3:.0f}"] = float(getattr(r, n))
        for n in ("external", "internal"):
            row[f"d {n} 6->9"] = row[f"{n} t=9"] - row[f"{n} t=6"]
        rows.append(row)
        print(
            f"{label:<24} ext {row['external t=6']:.5f} -> {row['external t=9']:.5f}"
            f"  int {row['internal t=6']:.5f} -> {row['internal t=9']:.5f}"
            f"  mean {row['mean_based_external t=6']:.5f} / {row['mean_based_internal t=6']:.5f}"
        )
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps({"ring model": "solid", "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
