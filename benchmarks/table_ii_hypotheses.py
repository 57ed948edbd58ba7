"""Table II revisited under three stated error hypotheses, beside the paper's numbers.

The paper's stage with the default solid ring model, periodic orbit. For each
hypothesis of `jaxgear.paper_table` (`"pin"`: planet 1's tangential pin-hole
error on top of the preset's 2 um mesh errors; `"ring_mesh"`: a comprehensive
ring-mesh error on planet 1 alone; `"tolerance"`: one fixed random draw of every
planet's pin-hole and mesh errors, mesh-error tolerance a quarter of the pin
tolerance) one amplitude is fitted to the paper's t = 6 mm internal coefficient
and the other three numbers are predicted; the fitted amplitude is also given as
a fraction of the planet bearing's deflection under the nominal load.

    .venv/bin/python benchmarks/table_ii_hypotheses.py --json benchmarks/table_ii_hypotheses.json

About two minutes on two CPU cores.
"""

import argparse
import json
import time

import jax

jax.config.update("jax_enable_x64", True)

import jaxgear  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    out = {"machine": "2-core CPU", "ring_model": "solid", "hypotheses": {}}
    for hypothesis in jaxgear.HYPOTHESES:
        start = time.perf_counter()
        table = jaxgear.paper_table(hypothesis=hypothesis)
        seconds = time.perf_counter() - start
        print(f"hypothesis: {hypothesis} ({seconds:.0f} s)")
        print(table.format(), flush=True)
        out["hypotheses"][hypothesis] = {
            "thickness_mm": [float(t) * 1e3 for t in table.thickness],
            "external": table.external.tolist(),
            "internal": table.internal.tolist(),
            "mean_based_external": table.mean_based_external.tolist(),
            "mean_based_internal": table.mean_based_internal.tolist(),
            "paper_external": table.paper_external.tolist(),
            "paper_internal": table.paper_internal.tolist(),
            "fitted_amplitude_m": table.fitted_error,
            "bearing_deflection_m": table.bearing_deflection,
            "fitted_fraction_of_bearing_deflection": table.fitted_fraction,
            "fit_residual": table.fit_residual,
            "seconds": seconds,
        }
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
